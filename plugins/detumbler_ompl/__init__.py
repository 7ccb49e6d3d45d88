"""OMPL adapters for detumbler's planners (installed with detumbler)."""
