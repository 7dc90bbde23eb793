"""Plants: run a trial of any arm on either engine (model or MuJoCo)."""

__all__: list[str] = []
