"""Point-cloud encoders behind one interface: (B, N, 3) -> (B, latent_dim)."""

from equivdp3.encoders import blind, dgcnn, equivdp3, pct, pointnet  # noqa: F401  (registers)
from equivdp3.encoders.base import PointCloudEncoder, check_points
from equivdp3.encoders.exceptions import InvalidPointCloud, UnknownEncoder
from equivdp3.encoders.registry import available, encoder_class, make

__all__ = [
    "PointCloudEncoder",
    "InvalidPointCloud",
    "UnknownEncoder",
    "available",
    "encoder_class",
    "make",
    "check_points",
]
