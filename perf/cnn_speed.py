"""The CNN feature extractor's inference time per image: by batch size, and
with each of its bit-identical speed-ups undone (udm.features.cnn): the
stride-1 convolutions' own padding and the stride-2 ones' reused pad buffer
(`pad_inside_convolutions`), and glibc keeping freed memory (`keep_freed_memory`).

One thread, as the pipeline runs the network; random network inputs of the
pipeline's shape (the time does not depend on the values).  Prints milliseconds
per image, best of --repeat, and whether the plain network's features equal the
built one's to the bit.  Asserts nothing.

    python perf/cnn_speed.py [--images 32] [--batch-sizes 1 4 32] [--repeat 3] [--without-kept-memory]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "workflow" / "scripts"))

from udm.features import cnn  # noqa: E402


def plain_model():
    """The network as the package builds it: every padding a ZeroPad2d copy."""
    from efficientnet_lite_pytorch import EfficientNet

    model = EfficientNet.from_name(cnn.MODEL_NAME)
    model.load_state_dict(torch.load(cnn.weights_path(), map_location="cpu", weights_only=True), strict=True)
    return model.eval()


def ms_per_image(model, inputs: np.ndarray, batch_size: int, repeat: int) -> tuple[float, np.ndarray]:
    best, features = float("inf"), None
    for _ in range(repeat):
        start = time.perf_counter()
        features = np.concatenate(
            [cnn.embed(model, inputs[i : i + batch_size]) for i in range(0, len(inputs), batch_size)]
        )
        best = min(best, time.perf_counter() - start)
    return 1000 * best / len(inputs), features


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--images", type=int, default=32, help="network inputs per timing (default 32)")
    ap.add_argument("--batch-sizes", type=int, nargs="+", default=[1, 4, 32], help="default 1 4 32")
    ap.add_argument("--repeat", type=int, default=3, help="timings per case; the fastest counts (default 3)")
    ap.add_argument(
        "--without-kept-memory",
        action="store_true",
        help="leave glibc's malloc as it is (the pipeline calls keep_freed_memory first; process-wide, "
        "so compare two runs)",
    )
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()

    torch.set_num_threads(1)
    if not args.without_kept_memory:
        cnn.keep_freed_memory()
    rng = np.random.default_rng(args.seed)
    inputs = rng.standard_normal((args.images, 3, cnn.INPUT_SIZE, cnn.INPUT_SIZE)).astype(np.float32)
    built, plain = cnn.load_model(), plain_model()
    memory = "glibc's default" if args.without_kept_memory else "freed memory kept (keep_freed_memory)"
    print(f"{args.images} images of {cnn.INPUT_SIZE} px, 1 thread, {memory}, best of {args.repeat}; ms per image")
    print("batch  as built  plain padding  (same bits)")
    for size in args.batch_sizes:
        fast, reference = ms_per_image(built, inputs, size, args.repeat)
        slow, features = ms_per_image(plain, inputs, size, args.repeat)
        print(f"{size:5d}  {fast:8.1f}  {slow:13.1f}  ({np.array_equal(features, reference)})")


if __name__ == "__main__":
    main()
