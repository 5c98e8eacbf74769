"""The bid-window protocol and the observation each bidder computes (paper section IV-A)."""
