"""Message plumbing: raw CDR of the large messages, messages to arrays and back, QoS, type definitions."""
