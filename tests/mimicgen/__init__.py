"""Tests for equivdp3.mimicgen (a package: test module names repeat across folders)."""
