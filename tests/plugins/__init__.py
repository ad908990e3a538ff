"""Plugin schemes the tests load by import path (``tests.plugins.<module>:<Class>``)."""
