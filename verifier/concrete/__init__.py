"""The concrete semantics, computed without a solver: the circuit interpreter (``semantics``), the same
batched over many windows with numpy (``batched``), how a motion becomes sensor input (``stimulus``), the
wheel logic (``logic``), window patterns (``patterns``) and activity figures (``activity``)."""
