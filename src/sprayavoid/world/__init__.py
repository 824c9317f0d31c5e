"""World: obstacles standing on the ground (vertical prisms) and the field (SPEC §5)."""
