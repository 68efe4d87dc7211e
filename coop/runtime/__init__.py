"""The bus runtime under the processes: Zenoh sessions, TLS files, access control, injected
network faults, liveliness, the plant's queries, real-time scheduling.
"""
