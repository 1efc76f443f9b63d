"""The learned embedding: the VAE and its pretraining per fold."""
