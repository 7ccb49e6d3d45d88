"""Viewing: meshcat scenes, self-contained pages, trajectory files, screenshots.

The scene modules (:mod:`~detumbler.viewer.viewer`, ``plan_page``, ``page``,
``scene``) import meshcat; importing this package or
:mod:`~detumbler.viewer.motion` does not.
"""
