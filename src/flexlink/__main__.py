"""`python -m flexlink`: the `flexlink` command line."""
from .cli import main

main()
