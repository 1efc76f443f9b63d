"""Generic image descriptors on numpy arrays: histograms, HOG, LBP, Gabor energies.

Each function returns a fixed-length float64 vector whatever the image content, and
never NaN: empty masks and constant images give zero (or uniform-free, all-zero)
histograms.  Images are small (the kernel extractor works at ~128 px), so plain
vectorised numpy plus a few OpenCV filters is fast enough.
"""

from __future__ import annotations

import cv2
import numpy as np

EPS = 1e-12


def normalized_histogram(indices: np.ndarray, n_bins: int, weights: np.ndarray | None = None) -> np.ndarray:
    """Histogram of integer bin indices, summing to 1 (all zeros if empty)."""
    hist = np.bincount(indices.ravel(), weights=None if weights is None else weights.ravel(), minlength=n_bins)
    hist = hist[:n_bins].astype(np.float64)
    total = hist.sum()
    return hist / total if total > EPS else hist


def bin_index(values: np.ndarray, low: float, high: float, n_bins: int) -> np.ndarray:
    """Equal-width bin index of each value in [low, high]; outside values are clipped."""
    idx = np.floor((np.asarray(values, dtype=np.float64) - low) / (high - low) * n_bins).astype(np.int64)
    return np.clip(idx, 0, n_bins - 1)


def l2_hys(vector: np.ndarray, clip: float = 0.2) -> np.ndarray:
    """Lowe/Dalal-Triggs normalisation: L2, clip large entries, L2 again."""
    v = vector / (np.linalg.norm(vector) + 1e-6)
    v = np.minimum(v, clip)
    return v / (np.linalg.norm(v) + 1e-6)


def gradients(image: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Central-difference gradients (dx, dy) of a float image (border replicated)."""
    img = np.asarray(image, dtype=np.float32)
    dx = cv2.Sobel(img, cv2.CV_32F, 1, 0, ksize=1, borderType=cv2.BORDER_REPLICATE)
    dy = cv2.Sobel(img, cv2.CV_32F, 0, 1, ksize=1, borderType=cv2.BORDER_REPLICATE)
    return dx.astype(np.float64), dy.astype(np.float64)


def hog_cells(image: np.ndarray, cells: int, bins: int = 9) -> np.ndarray:
    """Raw (un-normalised) HOG cell histograms, shape (cells, cells, bins).

    Unsigned orientations (0-180 degrees), magnitude-weighted, each gradient split
    linearly between its two nearest orientation bins.  The image should be square
    (the caller resizes the object's bounding box).
    """
    dx, dy = gradients(image)
    mag = np.hypot(dx, dy)
    angle = np.mod(np.arctan2(dy, dx), np.pi) / np.pi * bins  # in [0, bins)
    low = np.floor(angle).astype(np.int64)
    frac = angle - low
    low %= bins
    high = (low + 1) % bins
    h, w = image.shape
    rows = np.minimum(np.arange(h) * cells // h, cells - 1)
    cols = np.minimum(np.arange(w) * cells // w, cells - 1)
    cell = (rows[:, None] * cells + cols[None, :]) * bins
    n = cells * cells * bins
    hist = np.bincount((cell + low).ravel(), weights=(mag * (1 - frac)).ravel(), minlength=n)
    hist += np.bincount((cell + high).ravel(), weights=(mag * frac).ravel(), minlength=n)
    return hist.reshape(cells, cells, bins)


def hog_pyramid(image: np.ndarray, cells: int = 4, bins: int = 9) -> np.ndarray:
    """HOG at `cells` x `cells` and at half that resolution (cells pooled 2x2),
    each level L2-Hys normalised: cells**2*bins + (cells//2)**2*bins values."""
    fine = hog_cells(image, cells, bins)
    half = cells // 2
    coarse = fine.reshape(half, 2, half, 2, bins).sum(axis=(1, 3))
    return np.concatenate([l2_hys(fine.ravel()), l2_hys(coarse.ravel())])


def _uniform_lbp_tables() -> tuple[np.ndarray, np.ndarray]:
    """Lookup tables from an 8-bit LBP code to (a) its uniform-pattern label
    (58 uniform patterns -> 0..57, all others -> 58) and (b) its rotation-invariant
    uniform label (number of ones 0..8 if uniform, else 9)."""
    codes = np.arange(256)
    bits = (codes[:, None] >> np.arange(8)[None, :]) & 1
    transitions = np.sum(bits != np.roll(bits, 1, axis=1), axis=1)
    uniform = transitions <= 2
    u_table = np.full(256, 58, dtype=np.int64)
    u_table[uniform] = np.arange(int(uniform.sum()))
    riu_table = np.where(uniform, bits.sum(axis=1), 9).astype(np.int64)
    return u_table, riu_table


_U_TABLE, _RIU_TABLE = _uniform_lbp_tables()
N_LBP_UNIFORM = 59
N_LBP_RIU = 10


def lbp_codes(image: np.ndarray, radius: int) -> np.ndarray:
    """8-neighbour LBP codes on a square neighbourhood of the given integer radius
    (the 8 neighbours at offsets -r/0/+r; border pixels are compared with the
    replicated border).  Returns uint8 codes of the image's shape."""
    img = np.asarray(image, dtype=np.float32)
    r = radius
    padded = np.pad(img, r, mode="edge")
    h, w = img.shape
    offsets = [(-r, -r), (-r, 0), (-r, r), (0, r), (r, r), (r, 0), (r, -r), (0, -r)]
    code = np.zeros((h, w), dtype=np.int64)
    for bit, (dy, dx) in enumerate(offsets):
        neighbour = padded[r + dy : r + dy + h, r + dx : r + dx + w]
        code |= (neighbour >= img).astype(np.int64) << bit
    return code


def lbp_histograms(image: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """Uniform LBP histogram at radius 1 (59 bins) and rotation-invariant uniform
    histogram at radius 2 (10 bins), over the masked pixels, each summing to 1."""
    m = mask.astype(bool)
    u = _U_TABLE[lbp_codes(image, 1)][m]
    riu = _RIU_TABLE[lbp_codes(image, 2)][m]
    return np.concatenate([normalized_histogram(u, N_LBP_UNIFORM), normalized_histogram(riu, N_LBP_RIU)])


GABOR_WAVELENGTHS = (4.0, 8.0, 16.0)
GABOR_ORIENTATIONS = 4


def _gabor_bank() -> list[tuple[np.ndarray, np.ndarray]]:
    bank = []
    for lam in GABOR_WAVELENGTHS:
        sigma = 0.56 * lam  # about one octave bandwidth
        size = int(min(31, 2 * round(2.5 * sigma) + 1))
        for k in range(GABOR_ORIENTATIONS):
            theta = np.pi * k / GABOR_ORIENTATIONS
            even = cv2.getGaborKernel((size, size), sigma, theta, lam, 1.0, 0.0, ktype=cv2.CV_32F)
            odd = cv2.getGaborKernel((size, size), sigma, theta, lam, 1.0, np.pi / 2, ktype=cv2.CV_32F)
            even -= even.mean()  # zero DC: constant images give zero energy
            bank.append((even, odd))
    return bank


_GABOR_BANK = _gabor_bank()
N_GABOR = 2 * len(GABOR_WAVELENGTHS) * GABOR_ORIENTATIONS


def gabor_energies(image: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """Mean and standard deviation of the quadrature Gabor energy over the masked
    pixels, for 3 wavelengths x 4 orientations (24 values)."""
    img = np.asarray(image, dtype=np.float32)
    m = mask.astype(bool)
    out = np.zeros(N_GABOR)
    if not m.any():
        return out
    for i, (even, odd) in enumerate(_GABOR_BANK):
        e = cv2.filter2D(img, cv2.CV_32F, even, borderType=cv2.BORDER_REFLECT)
        o = cv2.filter2D(img, cv2.CV_32F, odd, borderType=cv2.BORDER_REFLECT)
        energy = np.sqrt(e[m].astype(np.float64) ** 2 + o[m].astype(np.float64) ** 2)
        out[2 * i] = energy.mean()
        out[2 * i + 1] = energy.std()
    return out


def signed_log(values: np.ndarray, scale: float = 1e-10) -> np.ndarray:
    """sign(x) * log10(1 + |x| / scale): a continuous log scale for values that
    span many decades and may be 0 or negative (Hu moments)."""
    v = np.asarray(values, dtype=np.float64)
    return np.sign(v) * np.log10(1.0 + np.abs(v) / scale)
