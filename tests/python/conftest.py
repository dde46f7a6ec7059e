"""Plain-python tests (no bpy): the add-on is `mimic`, loaded by the fixtures package."""

from fixtures import REPO, SHARED_DATA  # noqa: F401  (the tests import these from here)
