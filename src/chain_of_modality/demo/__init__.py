"""Demo folders: the input format, its readers and writers, loading, validation, saving."""

from chain_of_modality.demo.folder import (
    DemoParts,
    MultimodalDemo,
    infer_manifest,
    load_demo,
    save_demo,
    validate_demo,
)

__all__ = ["DemoParts", "MultimodalDemo", "infer_manifest", "load_demo", "save_demo", "validate_demo"]
