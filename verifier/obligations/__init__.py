"""What a spec claims and how each claim is decided: the solver obligations (``solver``, ``context``), the
enumeration engine (``enumerated``) and the choice between them (``engines``), activity bounds, the
traceability graph (``trace``), ``check --confirm``, counterexample texts (``explain``), causes
(``diagnose``), provenance, and the runner of them all (``runner``)."""
