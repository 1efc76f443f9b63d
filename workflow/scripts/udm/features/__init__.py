"""Visual features per image: classical RGB-D "kernel" features (`kernel`),
EfficientNet-Lite0 CNN features (`cnn`), and joining feature sets (`combine`).
Import the submodule you need: `kernel` loads OpenCV and `cnn` torch."""
