"""Closed-loop kinematic simulation of a vehicle spec (issue 4).

``vehicle`` (the differential-drive body and its ``.vehicle`` file), ``mate``
(scripted mate paths, ``.mate`` files), ``perception`` (geometry -> the stimulus
model's track), ``run`` (the closed loop and its metrics), ``output`` (CSV, PNG,
SVG, JSON), ``behaviour`` (the paper's two quantitative claims, checked on
simulated motions) and ``cli`` (``bvverify sim``).

Simulation is evidence, not proof: nothing here is an SMT obligation.
"""
