"""flexdae code generation: robot spec -> Kane's equations (CasADi) -> model IR."""
