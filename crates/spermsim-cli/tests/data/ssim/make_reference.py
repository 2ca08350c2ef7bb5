"""Make the SSIM reference pairs and record scikit-image's values.

Run from this folder with a Python that has scikit-image (the versions used are recorded in
reference.json):

    python3 -m venv /tmp/skvenv && /tmp/skvenv/bin/pip install scikit-image
    /tmp/skvenv/bin/python make_reference.py

Every image is 64 x 64, generated from a fixed seed, so the PNGs are the same on every run.
"""
import json

import numpy as np
import scipy
import skimage
from scipy import ndimage
from skimage.io import imsave
from skimage.metrics import structural_similarity

N = 64
rng = np.random.default_rng(20040401)


def base():
    y, x = np.mgrid[0:N, 0:N].astype(float)
    # A cell-like blob and some texture, values in [0, 1].
    blob = np.exp(-(((x - 30) / 11.0) ** 2 + ((y - 34) / 7.0) ** 2))
    texture = 0.15 * np.sin(0.45 * x) * np.cos(0.3 * y)
    return np.clip(0.2 + 0.6 * blob + texture, 0.0, 1.0)


def quantise(img, bits):
    top = 2**bits - 1
    dtype = np.uint8 if bits == 8 else np.uint16
    return np.round(np.clip(img, 0.0, 1.0) * top).astype(dtype)


ref = base()
pairs = {
    "noise": np.clip(ref + rng.normal(0.0, 0.08, ref.shape), 0.0, 1.0),
    "blur": ndimage.gaussian_filter(ref, 2.0),
    "shift": ndimage.shift(ref, (1.6, -2.3), order=1, mode="nearest"),
}
out = {
    "skimage": skimage.__version__,
    "scipy": scipy.__version__,
    "numpy": np.__version__,
    "call": "structural_similarity(a, b, gaussian_weights=True, sigma=1.5, "
    "use_sample_covariance=False, data_range=2**bits - 1)",
    "pairs": [],
}
for bits in (8, 16):
    a = quantise(ref, bits)
    name_a = f"reference_{bits}.png"
    imsave(name_a, a, check_contrast=False)
    for kind, img in pairs.items():
        b = quantise(img, bits)
        name_b = f"{kind}_{bits}.png"
        imsave(name_b, b, check_contrast=False)
        s = structural_similarity(
            a.astype(np.float64),
            b.astype(np.float64),
            gaussian_weights=True,
            sigma=1.5,
            use_sample_covariance=False,
            data_range=2**bits - 1,
        )
        out["pairs"].append({"a": name_a, "b": name_b, "bits": bits, "ssim": float(s)})
with open("reference.json", "w") as f:
    json.dump(out, f, indent=1)
    f.write("\n")
print(json.dumps(out, indent=1))
