"""The nearest-centroid example (nearest_centroid.py) on the VAE embedding
[mu, sigma] instead of the features: one classifier per latent size and VAE
seed, as UDM; its table rows and figure entries read `<name>-<latent>`.

It imports its functions from the other example, so editing that file reruns
this method's jobs too (docs/methods.md, "Reruns"):

    methods:
      centroid_z: {module: examples.plugins.nearest_centroid_embedding, params: {temperature: 0.1}}
"""

from examples.plugins.nearest_centroid import check_params, fit, predict_proba

INPUT = "embedding"
__all__ = ["INPUT", "check_params", "fit", "predict_proba"]
