// error[E0104]: 3:17
class A extends B { pole x: Pa; }
class B extends A { pole y: Pa; }
