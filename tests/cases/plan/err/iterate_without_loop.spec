// warning[W0206]: 12:9
// error[E0201]: 7:5
// `iterate` in a process with no loop to iterate is a warning; the error is the unknown `z`.
class Line { pole x; pole y; pole z; param k = 2; y = k * x; }
class Source { pole p; p = 1; }
scheme Straight {
    line: Line;
    s: Source;
    connect s.p = line.x;
    static {
        record line.y, line.z;
        iterate max 50;
    }
}
