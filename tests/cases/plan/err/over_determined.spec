// error[E0202]: 7:5
// Two pressure sources hold the same node.
class Source { param p0: Pa = 1e5; pole p: Pa; p = p0; }
class Gauge { pole p: Pa; var reading: Pa = p; }
scheme TwoSources {
    a: Source;
    b: Source(p0 = 2e5);
    g: Gauge;
    connect a.p = b.p = g.p;
    static { record g.reading; }
}
