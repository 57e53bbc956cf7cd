"""A linear Darcy-Brinkman drag for porescale (dimension-reduction term ``darcy_brinkman``)."""
