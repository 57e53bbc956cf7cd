"""A first-order divergence-free ISPH scheme for porescale (scheme ``df_euler``)."""
