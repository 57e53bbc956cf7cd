"""Tartakovsky & Meakin (2006) pairwise-force surface tension plugin for porescale (model ``pairwise``)."""
