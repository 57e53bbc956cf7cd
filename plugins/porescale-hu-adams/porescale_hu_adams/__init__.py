"""Hu & Adams (2006) surface-stress surface tension plugin for porescale (model ``hu_adams``)."""
