# Filled in by the server module.
