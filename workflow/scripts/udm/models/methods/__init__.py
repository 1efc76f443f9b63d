"""Classifier methods: the interface every method meets (`interface`), the
built-in svm and mlp, plug-ins named by import path and their study settings."""
