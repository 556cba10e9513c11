"""Media files: video and audio decoding and encoding (PyAV, wave) and the checks every reader shares."""
