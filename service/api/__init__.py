"""The HTTP API (DESIGN section 4): routes per resource, dependencies, schemas, problem+json."""
