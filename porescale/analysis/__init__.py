"""Analytic references, error metrics, comparison runner and plots."""
