"""Deployable models: the final classifiers on every instance, applying them
to new images and ranking words."""
