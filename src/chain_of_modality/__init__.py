"""Chain-of-Modality: manipulation programs from one multimodal human demonstration."""

__version__ = "0.1.0"
