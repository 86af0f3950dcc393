"""avil model: data loading, the AVIL network, training and evaluation."""
