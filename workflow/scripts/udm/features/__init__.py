"""Visual features per image: classical RGB-D "kernel" features (`kernel`),
EfficientNet-Lite0 CNN features (`cnn`), and joining feature sets (`combine`).

`cnn` imports torch lazily, so using the kernel features does not pay for it.
"""

from udm.features.combine import (
    combine_feature_tables,
    feature_frame,
    group_columns,
    load_feature_set,
    parse_feature_set,
)
from udm.features.kernel import GROUP_SIZES as KERNEL_GROUP_SIZES
from udm.features.kernel import extract_kernel_features


def extract_cnn_features(*args, **kwargs):
    """See `udm.features.cnn.extract_cnn_features` (imported on first use)."""
    from udm.features.cnn import extract_cnn_features as impl

    return impl(*args, **kwargs)


__all__ = [
    "KERNEL_GROUP_SIZES",
    "combine_feature_tables",
    "extract_cnn_features",
    "extract_kernel_features",
    "feature_frame",
    "group_columns",
    "load_feature_set",
    "parse_feature_set",
]
