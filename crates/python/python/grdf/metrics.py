"""Error metrics of an image against a reference: the runner's own (``runner::metrics``), as
sweeps record them. Images are arrays (height, width, 3) of linear RGB (converted to float32,
as the runner holds them). Averages run over pixels and channels; pixels of ``image`` with a
NaN or infinite channel are left out (and counted in ``compute(...)["nonfinite"]``); a
reference with non-finite pixels is refused.
"""


import numpy as np

from . import _grdf

__all__ = ["compute", "mse", "relmse", "relmse_trimmed", "flip", "ssim", "bias", "trimmed_count"]


def _image(name, value):
    a = np.asarray(value, dtype=np.float32)
    if a.ndim != 3 or a.shape[2] != 3:
        raise ValueError(f"{name}: expected an array of shape (height, width, 3), got {a.shape}")
    return np.ascontiguousarray(a)


def compute(image, reference):
    """Every metric the runner computes (one pass): ``mse``, ``rel_mse``, ``rel_mse_trimmed``
    and ``trimmed_pixels``, ``flip`` (mean HDR-FLIP at 67 pixels per degree), ``ssim`` (of the
    tone-mapped images at ``display_exposure``), ``bias`` (per channel), ``nonfinite``,
    ``pixels`` and HDR-FLIP's exposure range."""
    return _grdf.metrics(_image("image", image), _image("reference", reference))


def _pointwise(image, reference, eps):
    return _grdf.pointwise(_image("image", image), _image("reference", reference), float(eps))


def mse(image, reference):
    """Mean over finite pixels and channels of (x - r)^2."""
    return _pointwise(image, reference, _grdf.REL_MSE_EPSILON)["mse"]


def relmse(image, reference, eps=0.01):
    """Mean over finite pixels and channels of (x - r)^2 / (r^2 + eps); the sweeps' relMSE is
    eps = 0.01 (``REL_MSE_EPSILON``)."""
    return _pointwise(image, reference, eps)["rel_mse"]


def relmse_trimmed(image, reference, eps=0.01):
    """``relmse`` without the 0.1 % of pixels (``trimmed_count``) of largest per-pixel error."""
    return _pointwise(image, reference, eps)["rel_mse_trimmed"]


def flip(image, reference):
    """Mean HDR-FLIP error (0 identical, 1 largest); NaN for a black reference."""
    return compute(image, reference)["flip"]


def ssim(image, reference):
    """SSIM of the two images tone mapped at the reference's automatic exposure (1: identical)."""
    return compute(image, reference)["ssim"]


def bias(image, reference):
    """Per channel (R, G, B) mean over finite pixels of x - r."""
    return tuple(_pointwise(image, reference, _grdf.REL_MSE_EPSILON)["bias"])


def trimmed_count(pixels):
    """Pixels the trimmed relMSE leaves out of an image of ``pixels`` pixels (0.1 %, rounded
    down)."""
    if isinstance(pixels, bool) or not isinstance(pixels, int) or pixels < 0:
        raise ValueError(f"pixels={pixels!r}: expected a whole number >= 0")
    return _grdf.trimmed_count(pixels)


