"""The ground floor: the project's error base, atomic and signed files, Ray's setup, TensorBoard."""
