"""Random but structured point clouds and random SIM(3) transforms, for invariance checks.

Clouds are small scenes in metres, like a robot's egocentric view: a floor or table plane,
a box (its six faces), a cylinder (side and caps), sampled uniformly on their surfaces with
millimetre noise. Structured clouds matter: isotropic Gaussian blobs hide failures that only
show on flat, elongated or symmetric shapes."""

from __future__ import annotations

import math

import torch

from equivdp3.encoders.pointnet import random_rotations


def _box_surface(n: int, size: torch.Tensor, g: torch.Generator) -> torch.Tensor:
    """n points uniform on the surface of an axis-aligned box of edge lengths size (3,)."""
    sx, sy, sz = size.tolist()
    areas = torch.tensor([sy * sz, sy * sz, sx * sz, sx * sz, sx * sy, sx * sy])
    face = torch.multinomial(areas, n, replacement=True, generator=g)
    uv = torch.rand(n, 3, generator=g, dtype=torch.float64) - 0.5
    pts = uv * size
    axis = face // 2
    sign = (face % 2).to(torch.float64) * 2 - 1
    pts[torch.arange(n), axis] = sign * size[axis] / 2
    return pts


def _cylinder_surface(n: int, radius: float, height: float, g: torch.Generator) -> torch.Tensor:
    """n points uniform on a closed cylinder (axis z) of the given radius and height."""
    side, cap = 2 * math.pi * radius * height, math.pi * radius**2
    on_side = torch.rand(n, generator=g, dtype=torch.float64) < side / (side + 2 * cap)
    theta = torch.rand(n, generator=g, dtype=torch.float64) * 2 * math.pi
    r = torch.where(
        on_side,
        torch.full((n,), radius, dtype=torch.float64),
        radius * torch.rand(n, generator=g, dtype=torch.float64).sqrt(),
    )
    z_side = (torch.rand(n, generator=g, dtype=torch.float64) - 0.5) * height
    z_cap = torch.where(torch.rand(n, generator=g) < 0.5, -height / 2, height / 2).double()
    z = torch.where(on_side, z_side, z_cap)
    return torch.stack([r * theta.cos(), r * theta.sin(), z], dim=1)


def _plane(n: int, extent: torch.Tensor, g: torch.Generator) -> torch.Tensor:
    """n points uniform on a horizontal rectangle of extent (2,) at z = 0."""
    xy = (torch.rand(n, 2, generator=g, dtype=torch.float64) - 0.5) * extent
    return torch.cat([xy, torch.zeros(n, 1, dtype=torch.float64)], dim=1)


def structured_clouds(
    batch: int, num_points: int, generator: torch.Generator, noise: float = 1e-3
) -> torch.Tensor:
    """(batch, num_points, 3) float64 scenes: a plane under a randomly posed box and
    cylinder, each shape getting a random share of the points, plus Gaussian noise (metres)."""
    if batch < 1 or num_points < 1:
        raise ValueError(f"need batch >= 1 and num_points >= 1, got {batch}, {num_points}")
    g = generator
    clouds = []
    for _ in range(batch):
        share = torch.rand(3, generator=g, dtype=torch.float64) + 0.2
        counts = (share / share.sum() * num_points).floor().long()
        counts[0] += num_points - int(counts.sum())
        plane = _plane(int(counts[0]), 0.6 + 1.4 * torch.rand(2, generator=g).double(), g)
        box_size = 0.1 + 0.5 * torch.rand(3, generator=g, dtype=torch.float64)
        box = _box_surface(int(counts[1]), box_size, g)
        cyl = _cylinder_surface(
            int(counts[2]),
            0.03 + 0.15 * float(torch.rand(1, generator=g)),
            0.1 + 0.5 * float(torch.rand(1, generator=g)),
            g,
        )
        parts = [plane]
        for part in (box, cyl):
            world_R_part = random_rotations(1, dtype=torch.float64, generator=g)[0]
            offset = (torch.rand(3, generator=g, dtype=torch.float64) - 0.5) * torch.tensor(
                [0.8, 0.8, 0.0], dtype=torch.float64
            )
            offset[2] = 0.3 * float(torch.rand(1, generator=g))
            parts.append(part @ world_R_part.T + offset)
        cloud = torch.cat(parts)
        clouds.append(cloud[torch.randperm(num_points, generator=g)])
    out = torch.stack(clouds)
    return out + noise * torch.randn(out.shape, generator=g, dtype=torch.float64)


def random_translations(n: int, generator: torch.Generator, scale: float = 1.0) -> torch.Tensor:
    """(n, 3) float64 translations uniform in [-scale, scale]^3 metres."""
    return (torch.rand(n, 3, generator=generator, dtype=torch.float64) * 2 - 1) * scale


def random_scales(
    n: int, generator: torch.Generator, low: float = 0.5, high: float = 2.0
) -> torch.Tensor:
    """(n,) float64 uniform scales drawn log-uniformly in [low, high]."""
    u = torch.rand(n, generator=generator, dtype=torch.float64)
    return torch.exp(math.log(low) + u * (math.log(high) - math.log(low)))
