"""Harnesses that run many operations: seeds, batches, training and evaluation."""
