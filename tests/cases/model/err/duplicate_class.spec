// error[E0103]: 3:7
class A { pole x: Pa; }
class A { pole y: Pa; }
