/// A directed relation whose output is connected to its own input: the fixed point
/// `a = sin(a) + 1`, torn and solved like any loop.
class L {
    pole a;
    pole b;
    rel b from (a) { b = sin(a) + 1; }
}

scheme Loop {
    x0: L;
    connect x0.b = x0.a;
    static { record x0.a; }
}
