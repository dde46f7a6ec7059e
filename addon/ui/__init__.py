"""Mimic's sidebar: properties, panels and operators (registered by the package's __init__)."""
