"""Tests for equivdp3.experts (a package: test module names repeat across folders)."""
