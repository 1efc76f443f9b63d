"""Training the word classifiers: config checks, the inputs each method reads,
the training sets, their integer encoding, the one fold driver and the Arrow
layout of what it returns, and the fold jobs' tables joined."""
