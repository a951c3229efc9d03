"""hfplp-newton: HFPLP-DAAC disturbance-robust legged locomotion on Newton and Warp."""

__version__ = "0.1.0"
