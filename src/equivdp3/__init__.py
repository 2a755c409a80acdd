"""EquivDP3: a SIM(3)-invariant point-cloud encoder in a DP3 diffusion planner for the Unitree G1."""

__version__ = "0.1.0"
