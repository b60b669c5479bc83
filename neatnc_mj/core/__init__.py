"""The ground floor: the error base, atomic and signed files, signals, Ray's setup, TensorBoard."""
