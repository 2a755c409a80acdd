"""Build encoders by name: ``make("equivdp3", latent_dim=128)``."""

from __future__ import annotations

from collections.abc import Callable

from equivdp3.encoders.base import PointCloudEncoder
from equivdp3.encoders.exceptions import UnknownEncoder

_REGISTRY: dict[str, Callable[..., PointCloudEncoder]] = {}


def register(name: str):
    def deco(cls):
        _REGISTRY[name] = cls
        cls.registry_name = name
        return cls

    return deco


def available() -> list[str]:
    return list(_REGISTRY)


def encoder_class(name: str) -> Callable[..., PointCloudEncoder]:
    """The registered encoder class (its constructor's signature says what it takes)."""
    try:
        return _REGISTRY[name]
    except KeyError:
        raise UnknownEncoder(
            f"unknown encoder {name!r}; available: {', '.join(available())}"
        ) from None


def make(name: str, **cfg) -> PointCloudEncoder:
    return encoder_class(name)(**cfg)
