"""What every layer shares: artifact I/O, errors, seeds, rule logging, the
experiment plan and the shared name lists (`vocab`)."""
