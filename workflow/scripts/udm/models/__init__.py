"""What is learned: the standardizer, the VAE and its per-fold pretraining, the
logistic-regression solvers and the per-concept classifiers."""
