"""Training scripts for learned policies (run from a checkout: ``python -m train.<name>``)."""
