"""dfgym: Gymnasium benchmark for safe human-robot cooperation with the danger field."""

__version__ = "0.1.0"
