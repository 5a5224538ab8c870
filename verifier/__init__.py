"""bvverify: formal verification of Braitenberg vehicles driven by spiking neural networks."""

__version__ = "0.1.0"
