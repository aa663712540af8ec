"""The adversarial suite: hostile and degenerate inputs a new user may try, one test per case,
each named after the behaviour it pins (never passing by catching everything)."""
