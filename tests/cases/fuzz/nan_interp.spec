// Found by the robustness issue: `interp` of a NaN argument panicked at check time.
class T { param t = 0/0; param y = interp(t, [0, 1], [0, 1]); pole p; p = y; }
scheme S { x: T; static { record x.p; } }
