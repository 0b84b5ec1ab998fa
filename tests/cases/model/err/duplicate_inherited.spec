// error[E0105]: 4:9
class Base { pole p: Pa; }
class A extends Base {
    var p: Pa;
}
