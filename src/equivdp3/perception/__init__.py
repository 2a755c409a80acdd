"""Point clouds for the planner from depth: the crop and subsampling every camera shares, and
the path from a real depth image (``cloud_from_depth``)."""

from equivdp3.perception.cloud import crop_and_sample
from equivdp3.perception.depth import DepthInputError, Intrinsics, cloud_from_depth

__all__ = ["DepthInputError", "Intrinsics", "cloud_from_depth", "crop_and_sample"]
