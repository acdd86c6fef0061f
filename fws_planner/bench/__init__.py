"""The benchmark suite behind ``fws bench`` (a leaf: nothing imports it)."""
