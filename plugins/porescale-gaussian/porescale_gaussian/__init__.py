"""Truncated Gaussian kernel plugin for porescale."""
