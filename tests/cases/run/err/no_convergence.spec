// error[E0302]: 7:5
// An equation with no root (`x + 0.5 sign(x)` jumps over -0.1 at 0): the loop that solves it
// does not converge, and the error shows the equation with the last value and residual.
class Jump {
    param c = 0.1;
    pole x;
    x + 0.5 * sign(x) + c = 0;
}

scheme NoRoot {
    j: Jump;
    static {
        record j.x;
    }
}
