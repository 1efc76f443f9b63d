"""What is learned: the classifier methods, their training by the one fold
driver, the deployable final models and the VAE embedding; at the root the
shared numerics (standardizer, calibration, the logistic solvers)."""
