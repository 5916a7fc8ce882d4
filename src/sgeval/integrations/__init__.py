"""Integrations with RL libraries (imported on demand: ``sgeval.integrations.sb3`` needs
``pip install sgeval[sb3]``)."""
