"""What one training run is made of: `launch/run.py` and every sweep cell call `train.train`."""
