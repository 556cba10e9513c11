"""``python -m chain_of_modality.cli``: the ``com`` command."""

from chain_of_modality.cli.app import main

if __name__ == "__main__":
    main()
