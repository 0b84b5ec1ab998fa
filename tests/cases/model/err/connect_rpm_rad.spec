// error[E0126]: 6:13
class Engine { pole n: rpm; }
class Pump { pole om: rad/s; }
scheme S {
    e: Engine; p: Pump;
    connect e.n = p.om;
}
