"""Pictures of demonstrations and signals."""
