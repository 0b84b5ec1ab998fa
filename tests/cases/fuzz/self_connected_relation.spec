// Found by the million-case run of the robustness issue: a directed relation connected to its
// own input made a plan that failed `verify` (exit 2). It is a fixed point, torn and solved.
class L { pole a; pole b; rel b from (a) { b = sin(a) + 1; } }
scheme Loop { x0: L; connect x0.b = x0.a; static { record x0.a; } }
