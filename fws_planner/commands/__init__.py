"""Sub-commands of the ``fws`` CLI: one module each, with ``add_parser`` and ``run``."""
