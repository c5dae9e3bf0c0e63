"""Sub-commands of the ``smabundle`` CLI, one module each (see ``smabundle.cli``)."""
