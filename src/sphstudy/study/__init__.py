"""The study layer: campaigns, config validation, tables and plots (needs the ``workflow``
extra: pyyaml, jsonschema). Importing it has no side effects."""
