"""The degrees of freedom of the Lin & Parker (1999) model, by name (static)."""

import equinox as eqx


class Layout(eqx.Module):
    """Index of every degree of freedom (static)."""

    n_planets: int = eqx.field(static=True)
    ring_rotation_held: bool = eqx.field(static=True)

    @property
    def names(self) -> tuple[str, ...]:
        names = ["x_c", "y_c", "u_c", "x_r", "y_r"]
        if not self.ring_rotation_held:
            names.append("u_r")
        names += ["x_s", "y_s", "u_s"]
        for n in range(1, self.n_planets + 1):
            names += [f"zeta_{n}", f"eta_{n}", f"u_{n}"]
        return tuple(names)

    @property
    def size(self) -> int:
        return len(self.names)

    def index(self, name: str) -> int:
        return self.names.index(name)

    def planet(self, n: int) -> tuple[int, int, int]:
        """Indices of planet n's (zeta, eta, u), n from 0."""
        i = self.index(f"zeta_{n + 1}")
        return i, i + 1, i + 2
