// error[E0126]: 6:13
class V { state p: Pa = 0; der p = 0; }
scheme S {
    a: V;
    b: V;
    connect a.p = b.p;
}
